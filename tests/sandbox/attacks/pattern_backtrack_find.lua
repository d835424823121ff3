-- attack: string.find with a catastrophically backtracking pattern
-- covers: pattern matching with backtracking
-- expect: forbidden
-- message: backtrack
return { run = function() return string.find(string.rep('a', 1e6), '.-.-.-.-b') end }
