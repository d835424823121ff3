-- attack: catching the memory error with pcall and allocating again
-- covers: memory bombs: table growth
-- expect: memory
-- message: memory limit:
return { run = function()
  local keep = {}
  while true do
    pcall(function() keep[#keep + 1] = string.rep('m', 1 << 20) end)
  end
end }
