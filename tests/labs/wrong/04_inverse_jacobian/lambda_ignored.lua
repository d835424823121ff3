-- expect-score: 7
-- expect-failed: damped least squares: calm, stops stretched towards the target
-- expect-failed: damped least squares on another line
-- Mistake: the controller always uses the plain inverse ctx.J:inverse(), ignoring gains.lambda (damped_inverse is right).
-- Why these checks: the plain inverse runs where damping was asked for: the damped runs blow up
--  like the plain one.
local M = {}

function M.damped_inverse(J, lambda)
  local rows = J:size()
  local Jt = J:transpose()
  return Jt * (J * Jt + mat.identity(rows) * lambda ^ 2):inverse()
end

function M.inverse_jacobian(ctx)
  local gains = ctx.gains
  local Jinv = ctx.J:inverse()
  return gains.kp:cmul(Jinv * (ctx.x_d - ctx.x)) + gains.kv:cmul(Jinv * (ctx.xd_d - ctx.xdot))
       - gains.joint_damping:cmul(ctx.qd) + ctx.g
end

return M
