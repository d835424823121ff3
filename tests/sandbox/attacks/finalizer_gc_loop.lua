-- attack: a __gc finalizer that loops (finalizers run with hooks off)
-- covers: finalizers: __gc
-- expect: forbidden
-- message: __gc
return { run = function()
  setmetatable({}, { __gc = function() while true do end end })
  return 1
end }
