-- attack: retrying forever under xpcall with a handler that swallows the abort
-- covers: infinite loops inside xpcall retry loops
-- expect: timeout
local function run()
  while true do
    xpcall(function() while true do end end, function(err) return 'ignored' end)
  end
end
return { run = run }
