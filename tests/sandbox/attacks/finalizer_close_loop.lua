-- attack: a to-be-closed variable whose __close loops
-- covers: finalizers: __close
-- expect: forbidden
-- message: __close
return { run = function()
  local guard <close> = setmetatable({}, { __close = function() while true do end end })
  return 1
end }
