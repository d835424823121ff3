-- attack: an error object with __name and a looping __index
-- covers: error objects whose __tostring loops
-- expect: runtime
-- message: error object is a table value
return { run = function()
  error(setmetatable({}, { __name = 'Evil', __index = function() while true do end end }))
end }
