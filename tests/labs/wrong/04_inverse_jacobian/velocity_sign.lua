-- expect-score: 3
-- expect-failed: regulation with the plain inverse
-- expect-failed: regulation elsewhere
-- expect-failed: plain inverse: tracks, then blows up at the edge
-- expect-failed: damped least squares: calm, stops stretched towards the target
-- expect-failed: damped least squares on another line
-- Mistake: the velocity term has the wrong sign: Kv J* (xdot - xd_d) (negative damping).
-- Why these checks: negative damping: every run diverges; only damped_inverse's direct checks
--  pass.
local M = {}

function M.damped_inverse(J, lambda)
  local rows = J:size()
  local Jt = J:transpose()
  return Jt * (J * Jt + mat.identity(rows) * lambda ^ 2):inverse()
end

function M.inverse_jacobian(ctx)
  local gains = ctx.gains
  local Jinv = M.damped_inverse(ctx.J, gains.lambda)
  return gains.kp:cmul(Jinv * (ctx.x_d - ctx.x)) + gains.kv:cmul(Jinv * (ctx.xdot - ctx.xd_d))
       - gains.joint_damping:cmul(ctx.qd) + ctx.g
end

return M
