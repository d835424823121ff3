-- attack: an __index function that indexes itself: a metamethod chain through C
-- covers: C-stack exhaustion through metamethod chains
-- expect: runtime
-- message: stack overflow
return { run = function()
  local t = setmetatable({}, { __index = function(t, k) return t[k] end })
  return t.x
end }
