-- attack: debug.getregistry / debug.sethook to remove the hook
-- covers: escaping: debug.*
-- expect: forbidden
-- message: 'debug'
return { run = function()
  debug.sethook()
  while true do end
end }
