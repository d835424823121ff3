-- attack: weak tables (ephemeron chains make the collector's atomic phase quadratic)
-- covers: finalizers / collector work without hooks
-- expect: forbidden
-- message: __mode
return { run = function()
  local e = setmetatable({}, { __mode = 'k' })
  local k = {}
  for i = 1, 1e6 do local n = {} e[k] = n k = n end
  return 1
end }
