-- attack: gmatch and gsub with backtracking patterns via string methods
-- covers: pattern matching with backtracking
-- expect: forbidden
-- message: backtrack
return { run = function()
  local s = string.rep('a', 2e5)
  local n = 0
  for m in s:gmatch('a*a*a*c') do n = n + 1 end
  return n
end }
