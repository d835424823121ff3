-- attack: string.rep of '' with math.maxinteger, in a loop (Lua's own rep would loop 2^63 times)
-- covers: memory bombs: string.rep ... (also of "")
-- expect: timeout
return { run = function()
  for i = 1, math.huge do string.rep('', math.maxinteger) end
end }
