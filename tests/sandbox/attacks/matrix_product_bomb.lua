-- attack: products of 2000 x 2000 matrices (8e9 multiply-adds each) in a loop
-- covers: C functions that do unbounded work in one call (matrix products)
-- needs: matrices
-- expect: forbidden
-- message: matrix product
return { run = function()
  local A = mat.ones(2000, 2000)
  while true do A = A * A end
end }
