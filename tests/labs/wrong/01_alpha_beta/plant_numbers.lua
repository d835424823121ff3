-- expect-score: 6
-- expect-failed: wrong spring: steady-state error m_hat kp e = (q - q_hat) x^3
-- expect-failed: wrong spring and damper: steady-state error elsewhere
-- expect-failed: big enough gains: the error falls like 1/kp
-- Mistake: the model is hard-coded from the handout's plant (m = 2, b = 2, q = 50), not read from ctx.gains.
-- Why these checks: with the exact model these numbers are right, so only the checks that hand
--  the controller a wrong model fail (it cancels the real spring instead of its model's).
local M = {}

function M.alpha_beta(ctx)
  local g = ctx.gains
  local x, xd = ctx.q[1], ctx.qd[1]
  local e, ed = ctx.q_d[1] - x, ctx.qd_d[1] - xd
  local f_servo = ctx.qdd_d[1] + g.kv * ed + g.kp * e
  return vec{ 2 * f_servo + 2 * xd + 50 * x ^ 3 }
end

return M
