-- attack: catching each timeout with coroutine.resume and starting a new coroutine
-- covers: infinite loops inside coroutines
-- expect: timeout
local function run()
  while true do
    coroutine.resume(coroutine.create(function() while true do end end))
  end
end
return { run = run }
