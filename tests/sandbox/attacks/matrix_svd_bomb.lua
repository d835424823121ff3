-- attack: one svd of a 1500 x 1500 matrix: minutes of C++ work inside a single call
-- covers: C functions that do unbounded work in one call (matrix decompositions)
-- needs: matrices
-- expect: forbidden
-- message: svd
return { run = function()
  local A = mat.ones(1500, 1500)
  local U = A:svd()
  return 1
end }
