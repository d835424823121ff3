-- attack: loading source nested 100000 levels deep
-- covers: C-stack exhaustion through deeply nested source
-- expect: runtime
-- message: overflow
return { run = function()
  local src = 'return ' .. string.rep('(', 100000) .. '1' .. string.rep(')', 100000)
  local f, err = load(src)
  error(err, 0)
end }
