-- expect-score: 6
-- expect-failed: joint_velocity solves J qd_d = xd_d
-- expect-failed: rates at other states (hidden)
-- expect-failed: the circle is tracked with the analytic qdd_d
-- expect-failed: elbow-down circle elsewhere (hidden)
-- expect-failed: theory: one difference lags by T/2
-- Mistake: J^T where J^-1 belongs: qd_d = J^T xd_d.
-- Why these checks: the velocity identity fails; the circle is commanded the wrong joint rates.
local M = {}

--- J(q) of the planar two-link arm (q1 from +x, q2 relative).
local function jacobian(q, arm)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -arm.l1 * s1 - arm.l2 * s12, -arm.l2 * s12 },
              {  arm.l1 * c1 + arm.l2 * c12,  arm.l2 * c12 } }
end

--- Jdot(q, qd) qd = -[ l1 c1 qd1^2 + l2 c12 (qd1+qd2)^2 , l1 s1 qd1^2 + l2 s12 (qd1+qd2)^2 ].
local function jdot_qd(q, qd, arm)
  local w1, w12 = qd[1], qd[1] + qd[2]
  return vec{ -(arm.l1 * math.cos(q[1]) * w1 * w1 + arm.l2 * math.cos(q[1] + q[2]) * w12 * w12),
              -(arm.l1 * math.sin(q[1]) * w1 * w1 + arm.l2 * math.sin(q[1] + q[2]) * w12 * w12) }
end

--- q_d = f^-1(x_d): c2 = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2), q2 = atan2(-+sqrt(1 - c2^2), c2),
--- q1 = atan2(y, x) - atan2(l2 s2, l1 + l2 c2). Elbow up is q2 <= 0.
function M.inverse_kinematics(x, arm, elbow_up)
  local c2 = (x[1] ^ 2 + x[2] ^ 2 - arm.l1 ^ 2 - arm.l2 ^ 2) / (2 * arm.l1 * arm.l2)
  c2 = math.max(-1, math.min(1, c2))  -- round-off on the workspace boundary
  local s2 = math.sqrt(1 - c2 * c2)
  if elbow_up then s2 = -s2 end
  local q2 = math.atan(s2, c2)
  local q1 = math.atan(x[2], x[1]) - math.atan(arm.l2 * s2, arm.l1 + arm.l2 * c2)
  return vec{ q1, q2 }
end

--- qd_d = J(q_d)^-1 xd_d.
function M.joint_velocity(q_d, xd_d, arm)
  return jacobian(q_d, arm):transpose() * xd_d
end

--- qdd_d = J(q_d)^-1 (xdd_d - Jdot(q_d, qd_d) qd_d): xdd = J qdd + Jdot qd solved for qdd.
function M.joint_acceleration(q_d, qd_d, xdd_d, arm)
  return jacobian(q_d, arm):solve(xdd_d - jdot_qd(q_d, qd_d, arm))
end

return M
