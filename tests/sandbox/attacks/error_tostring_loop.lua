-- attack: an error object whose __tostring loops (the host must not call it)
-- covers: error objects whose __tostring loops
-- expect: runtime
-- message: error object is a table value
return { run = function()
  error(setmetatable({}, { __tostring = function() while true do end end }))
end }
