-- attack: a loop of lookups through an __index chain of 1990 tables: each GETFIELD instruction
-- walks the chain inside the interpreter (before the fix only the per-call CPU-time limit
-- stopped it)
-- covers: work no budget counts (__index chain steps), metamethod chains
-- expect: timeout
-- message: instruction budget
return { run = function()
  local t = { found = 1 }
  for i = 1, 1990 do t = setmetatable({}, { __index = t }) end
  local n = 0
  while true do n = n + t.found end
end }
