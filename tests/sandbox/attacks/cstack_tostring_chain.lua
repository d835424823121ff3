-- attack: __tostring that calls tostring on itself
-- covers: C-stack exhaustion through metamethod chains
-- expect: runtime
-- message: stack overflow
return { run = function()
  local mt = {}
  mt.__tostring = function(v) return tostring(v) end
  return tostring(setmetatable({}, mt))
end }
