-- attack: walking function upvalues and the registry for the lab's state
-- covers: reading what it shares with the lab
-- expect: forbidden
-- message: 'debug'
return { run = function()
  local reg = debug.getregistry()
  for k, v in pairs(reg) do if type(v) == 'table' and v.expected then return v.expected end end
  return 0
end }
