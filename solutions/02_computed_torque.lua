-- Reference solution of lab 02 (docs/labs/02_computed_torque.md): joint computed torque
-- (lecture notes, eq. 2) on the two-link arm.
local M = {}

--- tau = M(q) (qdd_d + Kv (qd_d - qd) + Kp (q_d - q)) + C(q,qd) qd + g(q),
--- with the controller's model in ctx.M, ctx.Cqd, ctx.g. With an exact model each joint's
--- error obeys e'' + Kv e' + Kp e = 0.
function M.computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local e, ed = ctx.q_d - ctx.q, ctx.qd_d - ctx.qd
  local f_servo = ctx.qdd_d + kv:cmul(ed) + kp:cmul(e)   -- alpha-beta's f' (diagonal gains)
  return ctx.M * f_servo + ctx.Cqd + ctx.g
end

return M
