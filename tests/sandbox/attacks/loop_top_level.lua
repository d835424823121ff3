-- attack: an infinite loop while the solution file is loaded
-- covers: infinite loops at top level
-- expect: timeout
while true do end
return { run = function() return 1 end }
