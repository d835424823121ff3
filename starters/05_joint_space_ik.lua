-- Lab 05 starter: the joint-based architecture (handout: docs/labs/05_joint_space_ik.md).
-- Copy this file, fill in the three functions, and run
--   osclab labs/05_joint_space_ik.lua --solution my05.lua
-- `arm` is a table { l1 = ..., l2 = ... } (link lengths [m]). Vectors: vec{a, b}, v[1];
-- matrices: mat{{a, b}, {c, d}}, A * v, A:solve(b) (= A^-1 b), A:transpose().
local M = {}

-- A helper you will want in both rate functions: J(q) of the two-link arm,
--   J = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]].
-- local function jacobian(q, arm) ... end

--- Inverse kinematics of the two-link arm.
---@param x osclab.Vec       tip position (x, y) [m], reachable
---@param arm table          { l1 = ..., l2 = ... }
---@param elbow_up boolean   true: the branch with q2 <= 0
---@return osclab.Vec q      joint angles (q1, q2) [rad]
function M.inverse_kinematics(x, arm, elbow_up)
  -- Hint: law of cosines for c2; choose the sign of s2 from elbow_up; q2 = math.atan(s2, c2)
  -- (Lua 5.4's two-argument atan is atan2); q1 = bearing of the tip minus the triangle's angle.
  return vec{ 0, 0 }
end

--- Desired joint rates from the desired tip velocity: qd_d = J(q_d)^-1 xd_d.
---@return osclab.Vec qd_d  [rad/s]
function M.joint_velocity(q_d, xd_d, arm)
  -- Hint: J at q_d (not at the measured q); solve, don't invert.
  return vec{ 0, 0 }
end

--- Desired joint accelerations, analytically: qdd_d = J^-1 (xdd_d - Jdot qd_d).
---@return osclab.Vec qdd_d  [rad/s^2]
function M.joint_acceleration(q_d, qd_d, xdd_d, arm)
  -- Hint: Jdot qd = -[l1 c1 qd1^2 + l2 c12 (qd1+qd2)^2, l1 s1 qd1^2 + l2 s12 (qd1+qd2)^2].
  return vec{ 0, 0 }
end

return M
