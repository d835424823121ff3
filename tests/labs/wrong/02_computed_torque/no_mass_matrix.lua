-- expect-score: 0
-- expect-failed: exact model: each joint follows its closed form
-- expect-failed: exact model: closed form from another pose with other gains
-- expect-failed: exact model: tracks a fast quintic move
-- expect-failed: exact model: tracks a move elsewhere
-- expect-failed: wrong model: steady-state error Kp^-1 M_hat^-1 (g - g_hat)
-- expect-failed: wrong model elsewhere: steady-state error as predicted
-- Mistake: alpha = M(q) is left out: the servo law is used directly as a torque.
-- Why these checks: the gains act on torques instead of accelerations: the error dynamics are no
--  longer e'' + Kv e' + Kp e = 0 and the steady-state errors lose their M_hat^-1.
local M = {}

function M.computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local e, ed = ctx.q_d - ctx.q, ctx.qd_d - ctx.qd
  local f_servo = ctx.qdd_d + kv:cmul(ed) + kp:cmul(e)
  return f_servo + ctx.Cqd + ctx.g
end

return M
