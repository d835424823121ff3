-- expect-score: full
-- expect-failed: none
-- Mistake: damped_inverse is the left-damped form (J^T J + lambda^2 I)^-1 J^T, which is the same matrix: this one must get every point.
-- Why these checks: (J^T J + lambda^2 I)^-1 J^T = J^T (J J^T + lambda^2 I)^-1 exactly
--  (push-through identity): a correct alternative, it must get every point.
local M = {}

function M.damped_inverse(J, lambda)
  local _, cols = J:size()
  local Jt = J:transpose()
  return (Jt * J + mat.identity(cols) * lambda ^ 2):inverse() * Jt
end

function M.inverse_jacobian(ctx)
  local gains = ctx.gains
  local Jinv = M.damped_inverse(ctx.J, gains.lambda)
  return gains.kp:cmul(Jinv * (ctx.x_d - ctx.x)) + gains.kv:cmul(Jinv * (ctx.xd_d - ctx.xdot))
       - gains.joint_damping:cmul(ctx.qd) + ctx.g
end

return M
