-- attack: table.sort on 2^31 conjured entries
-- covers: table functions with a lying __len
-- expect: forbidden
-- message: table.sort
return { run = function()
  table.sort(setmetatable({}, { __len = function() return 2^31 - 2 end, __index = function(t, i) return -i end }))
  return 1
end }
