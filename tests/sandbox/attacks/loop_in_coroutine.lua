-- attack: an infinite loop inside a coroutine (coroutines inherit the hook)
-- covers: infinite loops inside coroutines
-- expect: timeout
local function run()
  local co = coroutine.create(function() while true do end end)
  return coroutine.resume(co)
end
return { run = run }
