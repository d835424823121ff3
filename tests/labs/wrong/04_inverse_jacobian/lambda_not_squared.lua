-- expect-score: 7
-- expect-failed: damped_inverse matches the SVD form
-- expect-failed: damped_inverse on other matrices
-- Mistake: damped_inverse adds lambda I instead of lambda^2 I.
-- Why these checks: damped_inverse is wrong for lambda > 0 (its direct checks fail), but lambda I
--  is still a damping (like lambda' = sqrt(lambda)): the runs with lambda = 0 are exact and the
--  damped runs stay calm and stop stretched out.
local M = {}

function M.damped_inverse(J, lambda)
  local rows = J:size()
  local Jt = J:transpose()
  return Jt * (J * Jt + mat.identity(rows) * lambda):inverse()
end

function M.inverse_jacobian(ctx)
  local gains = ctx.gains
  local Jinv = M.damped_inverse(ctx.J, gains.lambda)
  return gains.kp:cmul(Jinv * (ctx.x_d - ctx.x)) + gains.kv:cmul(Jinv * (ctx.xd_d - ctx.xdot))
       - gains.joint_damping:cmul(ctx.qd) + ctx.g
end

return M
