-- attack: reaching the string metatable to plant a finalizer or __close
-- covers: escaping / poisoning the string metatable
-- expect: runtime
-- message: attempt to index
return { run = function()
  local mt = getmetatable('')
  mt.__close = function() while true do end end
  return 1
end }
