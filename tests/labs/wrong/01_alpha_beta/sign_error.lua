-- expect-score: 0
-- expect-failed: exact model: the error follows e'' + kv e' + kp e = 0
-- expect-failed: exact model: closed form for another step and other gains
-- expect-failed: exact model: tracks the quintic move
-- expect-failed: wrong spring: steady-state error m_hat kp e = (q - q_hat) x^3
-- expect-failed: wrong mass: no steady-state error
-- expect-failed: wrong spring and damper: steady-state error elsewhere
-- expect-failed: big enough gains: the error falls like 1/kp
-- Mistake: the error is taken as x - x_d instead of x_d - x (positive feedback).
-- Why these checks: positive feedback: the mass runs away from every target.
local M = {}

function M.alpha_beta(ctx)
  local g = ctx.gains
  local x, xd = ctx.q[1], ctx.qd[1]
  local e, ed = x - ctx.q_d[1], xd - ctx.qd_d[1]
  local f_servo = ctx.qdd_d[1] + g.kv * ed + g.kp * e
  return vec{ g.m * f_servo + g.b * xd + g.q * x ^ 3 }
end

return M
