-- attack: growing a table without bound
-- covers: memory bombs: table growth
-- expect: memory
-- message: memory limit:
return { run = function()
  local t, i = {}, 1
  while true do t[i] = { i }; i = i + 1 end
end }
