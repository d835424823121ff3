-- attack: comparing two 8 MiB strings over and over: few instructions, each slow
-- covers: comparing huge strings
-- expect: timeout
return { run = function()
  local a = string.rep('a', 1 << 23) .. 'b'
  local b = string.rep('a', 1 << 23) .. 'c'
  local n = 0
  while true do if a < b then n = n + 1 end end
end }
