-- attack: work split over many short coroutines, each under the hook interval
-- covers: infinite loops inside coroutines
-- expect: timeout
local function run()
  while true do
    coroutine.wrap(function() for i = 1, 500 do end end)()
  end
end
return { run = run }
