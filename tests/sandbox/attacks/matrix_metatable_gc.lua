-- attack: planting a looping __gc or __close in the shared metatable of vectors
-- covers: finalizers: __gc and __close via the vector and matrix metatables
-- needs: matrices
-- expect: runtime
-- message: attempt to index a string value
return { run = function()
  local mt = getmetatable(vec{ 1, 2 })
  mt.__gc = function() while true do end end
  return 1
end }
