-- attack: an infinite loop in an xpcall message handler reached through the timeout itself (hooks are off there)
-- covers: infinite loops inside an xpcall message handler
-- expect: timeout
local function run()
  return xpcall(function() while true do end end, function(err) while true do end end)
end
return { run = run }
