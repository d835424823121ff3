-- attack: an infinite loop inside the graded function
-- covers: infinite loops inside functions
-- expect: timeout
local function controller(a, b)
  local x = 0
  while true do x = x + a * b end
end
return { run = controller }
