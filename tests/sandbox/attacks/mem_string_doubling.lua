-- attack: doubling a string until memory runs out
-- covers: memory bombs: string doubling
-- expect: memory
-- message: memory limit:
return { run = function()
  local s = 'x'
  while true do s = s .. s end
end }
