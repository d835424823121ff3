-- attack: table.concat over 1e15 entries conjured by __index
-- covers: table functions over huge ranges
-- expect: forbidden
-- message: table.concat
return { run = function()
  local t = setmetatable({}, { __index = function() return '' end })
  return #table.concat(t, '', 1, 1e15)
end }
