-- attack: string.gsub with a replacement table whose __index is a chain of 1990 tables: each of
-- a million matches walks the chain inside the one gsub call, where no Lua instruction runs
-- (measured before the fix: 60 s per run, stopped only by the worker's RLIMIT_CPU)
-- covers: work no budget counts (__index chain steps inside a C call), metamethod chains
-- expect: timeout
-- message: instruction budget
return { run = function()
  local t = {}
  for i = 1, 1990 do t = setmetatable({}, { __index = t }) end
  local s = string.rep('a', 1000000)
  while true do s:gsub('.', t) end
end }
