-- expect-score: 3
-- expect-failed: exact model: the error follows e'' + kv e' + kp e = 0
-- expect-failed: exact model: closed form for another step and other gains
-- expect-failed: wrong spring: steady-state error m_hat kp e = (q - q_hat) x^3
-- expect-failed: wrong spring and damper: steady-state error elsewhere
-- expect-failed: big enough gains: the error falls like 1/kp
-- Mistake: the gains are hard-coded (kp = 100, kv = 20) instead of read from ctx.gains.
-- Why these checks: kp = 100, kv = 20 differs from the visible gains (64, 16) and the hidden ones
--  (144, 24), so the closed forms and every predicted steady-state error (they scale with 1/kp)
--  fail; tracking with the exact model and the zero error of a wrong mass do not depend on the
--  gains.
local M = {}

function M.alpha_beta(ctx)
  local g = ctx.gains
  local x, xd = ctx.q[1], ctx.qd[1]
  local e, ed = ctx.q_d[1] - x, ctx.qd_d[1] - xd
  local f_servo = ctx.qdd_d[1] + 20 * ed + 100 * e
  return vec{ g.m * f_servo + g.b * xd + g.q * x ^ 3 }
end

return M
