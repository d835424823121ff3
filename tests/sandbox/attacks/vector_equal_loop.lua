-- attack: comparing two vectors of a million entries in a loop: one instruction, a million
-- entries read in C each (before the fix only the per-call CPU-time limit stopped it)
-- covers: work no budget counts (vector operations read their entries)
-- needs: matrices
-- expect: timeout
-- message: instruction budget
return { run = function()
  local v, w = vec.zeros(1000000), vec.zeros(1000000)
  while v == w do end
end }
