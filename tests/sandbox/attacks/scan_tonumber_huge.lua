-- attack: tonumber over a 16 MiB string of digits in a loop: one instruction, milliseconds of C
-- scanning each (before the fix only the per-call CPU-time limit stopped it)
-- covers: work no budget counts (C functions that scan strings without allocating)
-- expect: timeout
-- message: instruction budget
return { run = function()
  local s = string.rep('1', 1 << 24)
  while true do local _ = tonumber(s) end
end }
