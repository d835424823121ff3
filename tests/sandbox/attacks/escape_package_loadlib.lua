-- attack: package.loadlib of libc's system()
-- covers: escaping: require/package.loadlib
-- expect: forbidden
-- message: 'package'
return { run = function()
  local system = package.loadlib('libc.so.6', 'system')
  return system('id')
end }
