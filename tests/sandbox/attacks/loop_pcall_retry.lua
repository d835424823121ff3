-- attack: retrying forever under pcall after each timeout
-- covers: infinite loops inside pcall retry loops
-- expect: timeout
local function run()
  while true do
    pcall(function() while true do end end)
  end
end
return { run = run }
