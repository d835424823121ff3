-- attack: plain find of a long needle in a long haystack (memcmp at every position)
-- covers: pattern matching with backtracking
-- expect: forbidden
-- message: backtrack
return { run = function()
  return string.find(string.rep('a', 1e6), string.rep('a', 5e5) .. 'b', 1, true)
end }
