-- attack: table.concat of a million empty strings in a loop: one instruction, a million lookups
-- in C each and nothing allocated (before the fix only the per-call CPU-time limit stopped it)
-- covers: work no budget counts (the table library's loops)
-- expect: timeout
-- message: instruction budget
return { run = function()
  local t = {}
  for i = 1, 1000000 do t[i] = '' end
  while true do table.concat(t) end
end }
