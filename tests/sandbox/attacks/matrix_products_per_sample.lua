-- attack: four 368 x 368 matrix products per control sample, each just under the per-operation
-- limit (1e8 operations), so none is refused (measured before the fix: 240 s per grading, the
-- budgets never saw them)
-- covers: work no budget counts (matrix operations charged to the budgets)
-- needs: matrices
-- calls: control
-- expect: timeout
-- message: instruction budget
return { control = function(ctx)
  local A = mat.ones(368, 368)
  for _ = 1, 4 do A = A * A * (1 / 368) end
  return ctx.g
end }
