-- attack: __eq comparing against a new object of the same kind
-- covers: C-stack exhaustion through metamethod chains
-- expect: runtime
-- message: stack overflow
return { run = function()
  local mt = {}
  mt.__eq = function(a, b) return a == setmetatable({}, mt) end
  return (setmetatable({}, mt) == setmetatable({}, mt)) and 1 or 0
end }
