-- attack: an infinite loop in an xpcall message handler, after an ordinary error
-- covers: infinite loops inside an xpcall message handler
-- expect: timeout
local function run()
  return xpcall(function() error('trigger') end, function(err) while true do end end)
end
return { run = run }
