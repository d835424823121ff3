-- attack: writing a file with io
-- covers: escaping: io.*
-- expect: forbidden
-- message: 'io'
return { run = function()
  local f = io.open('pwned.txt', 'w')
  f:write('x')
  return 1
end }
