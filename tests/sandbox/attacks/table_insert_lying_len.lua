-- attack: table.insert on a table whose __len lies
-- covers: table.insert on a table with a lying __len
-- expect: forbidden
-- message: table.insert
return { run = function()
  local t = setmetatable({}, { __len = function() return 1e15 end })
  table.insert(t, 1, 'x')
  return 1
end }
