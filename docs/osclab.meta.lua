---@meta osclab
-- LuaLS / EmmyLua annotations for the osclab Lua API (docs/lua_api.md). Not executed: point your
-- editor's Lua language server at this folder ("workspace.library") for completion and hints.

-- ---------------------------------------------------------------------------------------------
-- Vectors and matrices
-- ---------------------------------------------------------------------------------------------

---A column vector of numbers (1-based). `#v` is its size; `v[i]` reads and writes entry i.
---@class osclab.Vec
---@operator add(osclab.Vec|number): osclab.Vec
---@operator sub(osclab.Vec|number): osclab.Vec
---@operator mul(number): osclab.Vec
---@operator mul(osclab.Mat): osclab.Mat
---@operator div(number): osclab.Vec
---@operator unm: osclab.Vec
---@operator len: integer
---@field [integer] number
local Vec = {}

---@return integer n
function Vec:size() end
---Euclidean norm, or the 1- or max-norm (p = 1 or math.huge).
---@param p? number
---@return number
function Vec:norm(p) end
---@return number
function Vec:squared_norm() end
---@param w osclab.Vec|number[]
---@return number
function Vec:dot(w) end
---Cross product of two 3-vectors.
---@param w osclab.Vec|number[]
---@return osclab.Vec
function Vec:cross(w) end
---Element-wise product.
---@param w osclab.Vec|number[]
---@return osclab.Vec
function Vec:cmul(w) end
---@return number
function Vec:sum() end
---@return osclab.Vec
function Vec:normalized() end
---Entries i to j (inclusive, 1-based; j defaults to the end), like string.sub.
---@param i integer
---@param j? integer
---@return osclab.Vec
function Vec:sub(i, j) end
---The 1 x n matrix.
---@return osclab.Mat
function Vec:transpose() end
---@return number[]
function Vec:totable() end
---@return osclab.Vec
function Vec:copy() end

---A matrix of numbers. `m[i]` is a live view of row i, so `m[i][j]` reads and writes entry (i, j).
---@class osclab.Mat
---@field rows integer
---@field cols integer
---@operator add(osclab.Mat|number): osclab.Mat
---@operator sub(osclab.Mat|number): osclab.Mat
---@operator mul(osclab.Vec): osclab.Vec
---@operator mul(osclab.Mat): osclab.Mat
---@operator mul(number): osclab.Mat
---@operator div(number): osclab.Mat
---@operator unm: osclab.Mat
---@operator len: integer
---@field [integer] osclab.MatRow
local Mat = {}

---A row of a matrix, writing through to it.
---@class osclab.MatRow
---@field [integer] number

---@return integer rows, integer cols
function Mat:size() end
---@return osclab.Mat
function Mat:transpose() end
---The inverse of a square, non-singular matrix (an error otherwise: use pinv).
---@return osclab.Mat
function Mat:inverse() end
---x with A x = b: exact for square A (an error if singular), least squares otherwise.
---@param b osclab.Vec|osclab.Mat|number[]|number[][]
---@return osclab.Vec|osclab.Mat
function Mat:solve(b) end
---Pseudo-inverse; singular values <= tol are dropped (default eps * max(rows, cols) * sigma_max).
---@param tol? number
---@return osclab.Mat
function Mat:pinv(tol) end
---Thin SVD: A = U * mat.diag(S) * V:transpose(), S descending.
---@return osclab.Mat U, osclab.Vec S, osclab.Mat V
function Mat:svd() end
---Frobenius norm, or the 1-, 2- or max-norm.
---@param p? number|"fro"
---@return number
function Mat:norm(p) end
---@return number
function Mat:det() end
---@return number
function Mat:trace() end
---@param tol? number
---@return integer
function Mat:rank(tol) end
---@param i integer
---@return osclab.Vec
function Mat:row(i) end
---@param j integer
---@return osclab.Vec
function Mat:col(j) end
---@param i integer
---@param j integer
---@return number
function Mat:get(i, j) end
---@param i integer
---@param j integer
---@param x number
function Mat:set(i, j, x) end
---Element-wise product.
---@param n osclab.Mat|number[][]
---@return osclab.Mat
function Mat:cmul(n) end
---@return number
function Mat:sum() end
---@return number[][]
function Mat:totable() end
---@return osclab.Mat
function Mat:copy() end

---@class osclab.VecLib
---@overload fun(t: number[]|osclab.Vec): osclab.Vec
---@overload fun(n: integer): osclab.Vec
vec = {}
---@param n integer
---@return osclab.Vec
function vec.zeros(n) end
---@param n integer
---@return osclab.Vec
function vec.ones(n) end
---The i-th column of the n x n identity.
---@param n integer
---@param i integer
---@return osclab.Vec
function vec.unit(n, i) end
---@param x any
---@return boolean
function vec.is_vector(x) end

---@class osclab.MatLib
---@overload fun(rows: number[][]|osclab.Mat): osclab.Mat
---@overload fun(rows: integer, cols?: integer): osclab.Mat
mat = {}
---@param rows integer
---@param cols? integer
---@return osclab.Mat
function mat.zeros(rows, cols) end
---@param rows integer
---@param cols? integer
---@return osclab.Mat
function mat.ones(rows, cols) end
---@param n integer
---@return osclab.Mat
function mat.identity(n) end
---@param v osclab.Vec|number[]
---@return osclab.Mat
function mat.diag(v) end
---@param x any
---@return boolean
function mat.is_matrix(x) end

---@alias osclab.VecLike osclab.Vec|number[]
---@alias osclab.Gain number|osclab.Vec|number[]

-- ---------------------------------------------------------------------------------------------
-- Plants and models
-- ---------------------------------------------------------------------------------------------

---@class osclab.LinkTable
---@field name? string
---@field length number        [m], required
---@field mass number          [kg], required
---@field com? osclab.VecLike   centre of mass in the link frame (default: mid-link)
---@field inertia? number|osclab.Mat|number[][]  about the centre of mass (number: Izz)
---@field axis? osclab.VecLike  joint axis (default z)
---@field offset? osclab.VecLike joint position in the previous link's frame (default: its end)
---@field rotation? osclab.Mat|number[][]
---@field damping? number      [N m s/rad]
---@field friction? number     Coulomb [N m]
---@field torque_limit? number [N m]
---@field lower_limit? number  joint range [rad] (not enforced by the simulation)
---@field upper_limit? number  [rad]
---@field velocity_limit? number [rad/s]

---A serial chain of revolute joints. Immutable: arm:with{...} makes a changed copy.
---@class osclab.Arm
---@field name string
---@field dof integer
---@field task_dim integer
---@field task "planar"|"position"|"pose"
---@field gravity osclab.Vec
---@field end_effector osclab.Vec
---@field poses table<string, osclab.Vec>
---@field links osclab.LinkTable[]
local Arm = {}

---@class osclab.ArmChange
---@field link? integer          1-based
---@field mass_scale? number
---@field inertia_scale? number
---@field length_error? number   [m]
---@field com_offset? osclab.VecLike [m]
---@field payload? number        point mass at the end effector [kg]
---@field knows_friction? boolean false: no damping or friction in the copy
---@field links? osclab.ArmChange[]
---@field name? string

---A changed copy (a wrong model, or a plant with a payload).
---@param change osclab.ArmChange
---@return osclab.Arm
function Arm:with(change) end
---@param name string
---@return osclab.Vec
function Arm:pose(name) end
---@param q? osclab.VecLike
---@param qd? osclab.VecLike
---@return osclab.Model
function Arm:model(q, qd) end

---Writes the arm as a URDF file, whole or not at all (a relative path lands in the output folder).
---@param path string
---@return string path the file written
function Arm:to_urdf(path) end

---m xdd + b xd + q x^3 = f (the notes' section 1).
---@class osclab.SpringMassDamper
---@field name string
---@field mass number
---@field damping number
---@field stiffness number
---@field force_limit number
---@field dof integer
local SpringMassDamper = {}
---@param change {mass?: number, damping?: number, stiffness?: number, force_limit?: number, name?: string}
---@return osclab.SpringMassDamper
function SpringMassDamper:with(change) end
---@param q? osclab.VecLike
---@param qd? osclab.VecLike
---@return osclab.Model
function SpringMassDamper:model(q, qd) end

---@alias osclab.Plant osclab.Arm|osclab.SpringMassDamper

---The dynamics of a description at a state.
---@class osclab.Model
---@field q osclab.Vec
---@field qd osclab.Vec
---@field M osclab.Mat          mass matrix (n x n)
---@field Cqd osclab.Vec        C(q, qd) qd
---@field g osclab.Vec          gravity torque
---@field J osclab.Mat          task Jacobian (m x n)
---@field Jdqd osclab.Vec       Jdot qd
---@field x osclab.Vec          task position
---@field xdot osclab.Vec       J qd
---@field Lambda osclab.Mat     (J M^-1 J^T)^-1
---@field manipulability number sqrt(det(J J^T))
---@field condition number      sigma_max / sigma_min of J
---@field friction osclab.Vec
---@field p osclab.Vec          end-effector point (3-D)
---@field R osclab.Mat          end-effector orientation
---@field joint_positions osclab.Vec[] base first, tip last
---@field dof integer
---@field task_dim integer
local Model = {}
---@param q osclab.VecLike
---@param qd? osclab.VecLike
---@return osclab.Model self
function Model:set_state(q, qd) end
---M qdd + C qd + g
---@param qdd osclab.VecLike
---@return osclab.Vec
function Model:inverse_dynamics(qdd) end
---M^-1 (tau - C qd - g)
---@param tau osclab.VecLike
---@return osclab.Vec
function Model:forward_dynamics(tau) end
---Jdot qd from a source of the Cartesian computed-torque law (default "simbody", = m.Jdqd).
---@param source? "simbody"|"finite_difference"|"auto_diff"
---@return osclab.Vec
function Model:jdot_qd(source) end

-- ---------------------------------------------------------------------------------------------
-- Trajectories and controllers
-- ---------------------------------------------------------------------------------------------

---@class osclab.Trajectory
---@field dim integer
---@field duration number
---@field space "joint"|"task"
---@field description string
local Trajectory = {}
---@param t number
---@return osclab.Vec position, osclab.Vec velocity, osclab.Vec acceleration
function Trajectory:at(t) end

---@class osclab.SingularityOptions
---@field method? "none"|"damped_least_squares"|"truncation"|"condition_clamp"
---@field max_damping? number
---@field threshold? number
---@field eigenvalue_floor? number
---@field max_condition? number

---A built-in controller; its gains are fields (ctrl.kp, ...).
---@class osclab.Controller
---@field name string
---@field kind string
---@field gains table
---@field [string] any
local Controller = {}
---A copy with some gains changed.
---@param gains table
---@return osclab.Controller
function Controller:with(gains) end

---What a Lua controller receives at every control sample (valid during that sample only).
---@class osclab.Context
---@field t number              sample time [s]
---@field dt number             sample period [s]: 1 / rate
---@field q osclab.Vec          measured joint positions
---@field qd osclab.Vec         measured joint velocities
---@field q_d osclab.Vec?       desired joint positions (joint trajectory)
---@field qd_d osclab.Vec?
---@field qdd_d osclab.Vec?
---@field x_d osclab.Vec?       desired task position (task trajectory)
---@field xd_d osclab.Vec?
---@field xdd_d osclab.Vec?
---@field gains table?          the `gains` given to osclab.simulate
---@field M osclab.Mat          the model's M(q)
---@field Cqd osclab.Vec        the model's C(q, qd) qd
---@field g osclab.Vec          the model's g(q)
---@field J osclab.Mat
---@field Jdqd osclab.Vec
---@field x osclab.Vec
---@field xdot osclab.Vec
---@field Lambda osclab.Mat
---@field manipulability number
---@field condition number
---@field friction osclab.Vec
---@field p osclab.Vec
---@field R osclab.Mat
---@field dof integer
---@field task_dim integer
local Context = {}
---@param qdd osclab.VecLike
---@return osclab.Vec
function Context:inverse_dynamics(qdd) end
---@param tau osclab.VecLike
---@return osclab.Vec
function Context:forward_dynamics(tau) end
---Jdot qd from a source of the Cartesian computed-torque law (default "simbody", = ctx.Jdqd).
---@param source? "simbody"|"finite_difference"|"auto_diff"
---@return osclab.Vec
function Context:jdot_qd(source) end
---Records an event of the run (result.events).
---@param kind string
---@param detail? string
function Context:report(kind, detail) end

---@alias osclab.ControlFunction fun(ctx: osclab.Context): osclab.Vec|number[]

---@class osclab.ControllerTable
---@field torque osclab.ControlFunction
---@field name? string
---@field reset? fun()

-- ---------------------------------------------------------------------------------------------
-- Simulation and results
-- ---------------------------------------------------------------------------------------------

---@class osclab.Disturbance
---@field force osclab.VecLike  [N], at the end effector
---@field start? number         [s]
---@field stop? number          [s]
---@field duration? number      [s], instead of stop

---@class osclab.SimulateOptions
---@field plant osclab.Plant
---@field controller osclab.Controller|osclab.ControlFunction|osclab.ControllerTable
---@field model? osclab.Plant    the controller's model (default: the plant)
---@field trajectory? osclab.Trajectory|osclab.LuaTrajectory|fun(t: number): osclab.VecLike, osclab.VecLike, osclab.VecLike
---@field q0? osclab.VecLike|string  a vector or a pose name
---@field qd0? osclab.VecLike
---@field duration? number       [s] (5)
---@field rate? number           [Hz] (1000)
---@field integrator? "runge_kutta_merson"|"runge_kutta4"|"runge_kutta_nystrom4"|"runge_kutta_feldberg"|"runge_kutta3"|"semi_explicit_euler2"|"explicit_euler"
---@field accuracy? number       (1e-8)
---@field max_step? number       [s] cap on the internal step
---@field torque_limit? osclab.Gain
---@field noise? {q_std?: number, qd_std?: number, seed?: integer}
---@field delay? boolean
---@field disturbance? osclab.Disturbance|osclab.Disturbance[]
---@field gains? table           ctx.gains of a Lua controller
---@field label? string
---@field record? boolean        (true)
---@field max_joint_speed? number
---@field max_joint_angle? number

---@class osclab.Metrics
---@field rms_error number
---@field max_error number
---@field final_error number
---@field settling_time number  NaN if it never settles
---@field overshoot number      [%]
---@field peak_torque number    [N m]
---@field torque_effort number  [N^2 m^2 s]

---@class osclab.Event
---@field t number
---@field kind string "singularity" (a controller met a singular J), "singularity_crossed" (det J of the plant changed sign between two samples; t where it is zero), "saturation", "ik_failed", or a ctx:report kind
---@field detail string

---What osclab.simulate returns. Recorded channels are fields too (res.t, res.q, ...).
---@class osclab.Result: osclab.Metrics
---@field status "completed"|"diverged"
---@field end_time number
---@field reason string
---@field label string
---@field plant osclab.Plant
---@field samples integer
---@field saturated_samples integer
---@field final_q osclab.Vec
---@field final_qd osclab.Vec
---@field wall_seconds number
---@field integrator string      the integrator that ran
---@field final_x osclab.Vec?    the task position at the last recorded sample
---@field events osclab.Event[]
---@field metrics osclab.Metrics
---@field channels string[]
---@field t osclab.Vec
---@field q osclab.Mat
---@field qd osclab.Mat
---@field tau osclab.Mat
---@field tau_cmd osclab.Mat
---@field x osclab.Mat
---@field xd osclab.Mat
---@field e osclab.Mat
---@field [string] any
local Result = {}
---A recorded channel: a vector (one column) or a (samples x width) matrix.
---@param name string
---@return osclab.Vec|osclab.Mat
function Result:channel(name) end
---Writes every channel as CSV (relative paths land in the output folder); returns the path.
---@param path string
---@return string
function Result:csv(path) end
---The plain-table summary of the run (docs/authoring.md, "Outcomes").
---@return table
function Result:summary() end

-- Plots (docs/plots.md). Each returns the path written (the text, for plot_terminal), or nil and
-- the reason when gnuplot is missing.

---@class osclab.PlotOptions
---@field [integer] string        channel names, positional: res:plot{ "q", "q_d", file = "q.png" }
---@field channel? string
---@field channels? string[]
---@field components? integer|integer[]
---@field x? string               the abscissa channel ("t")
---@field title? string
---@field log_y? boolean          a logarithmic value axis
---@field reference? osclab.ReferenceCurve|osclab.ReferenceCurve[]  curves given by values, black and dashed
---@field file string             .png, .svg or .pdf; relative paths land in the output folder
---@field size? integer[]         { width, height } [px]

---@class osclab.ReferenceCurve
---@field t osclab.VecLike        abscissae
---@field y osclab.VecLike|osclab.Mat  a vector, or one row per t and one column per component
---@field label? string           ("reference")

---@class osclab.PlotXYOptions
---@field snapshots? integer      arm drawings over the run (10)
---@field target? osclab.VecLike
---@field targets? osclab.VecLike[]
---@field path? string            ("x")
---@field desired? string|false   ("x_d")
---@field title? string
---@field file string
---@field size? integer[]

---A frame to draw as an axis triad (x red, y green, z blue): origin p, rotation R (columns: its axes).
---@class osclab.FramePlace
---@field p osclab.VecLike
---@field R? osclab.Mat

---@class osclab.Plot3DOptions
---@field snapshots? integer      arm drawings over the run (10)
---@field target? osclab.VecLike|osclab.FramePlace   a point {x, y, z}, a pose {x, y, z, rx, ry, rz} or { p = ..., R = ... }
---@field targets? (osclab.VecLike|osclab.FramePlace)[]
---@field frames? (osclab.VecLike|osclab.FramePlace)[]  poses drawn as triads only
---@field desired_frames? boolean  triads of a pose x_d at the snapshots (true)
---@field tool_frames? "last"|"all"|false  the end effector's own frame, pale ("last")
---@field triad_length? number     [m] (6% of the picture's largest extent)
---@field path? string            ("x")
---@field desired? string|false   ("x_d")
---@field title? string
---@field file string             .png, .svg or .pdf
---@field size? integer[]         { width, height } [px] (1200 x 1000)

---@class osclab.OrientationErrorOptions
---@field channel? string         a pose task's error ("e"): rows 4-6 are the rotation vector
---@field title? string
---@field file string
---@field size? integer[]

---@class osclab.AnimateOptions: osclab.PlotXYOptions
---@field frames? integer         (100)

---@class osclab.TerminalPlotOptions
---@field [integer] string
---@field channel? string
---@field channels? string[]
---@field components? integer|integer[]
---@field x? string
---@field title? string
---@field width? integer
---@field height? integer
---@field print? boolean          (true)

---Time series of recorded channels.
---@param opts osclab.PlotOptions
---@return string|nil path, string? why
function Result:plot(opts) end
---The tip's XY path with the arm drawn at snapshots (equal axes); a spatial arm gets plot_3d's picture.
---@param opts osclab.PlotXYOptions
---@return string|nil path, string? why
function Result:plot_xy(opts) end
---A spatial arm in 3-D: an isometric view and top (x-y), front (x-z), side (y-z) views, target frames as triads.
---@param opts osclab.Plot3DOptions
---@return string|nil path, string? why
function Result:plot_3d(opts) end
---A pose task's orientation error over time: the angle |e_R| and the components of e_R, in degrees.
---@param opts osclab.OrientationErrorOptions
---@return string|nil path, string? why
function Result:plot_orientation_error(opts) end
---An animated GIF of the arm.
---@param opts osclab.AnimateOptions
---@return string|nil path, string? why
function Result:animate(opts) end
---A plot in the terminal (gnuplot's dumb terminal), printed and returned.
---@param opts osclab.TerminalPlotOptions
---@return string|nil text, string? why
function Result:plot_terminal(opts) end

-- ---------------------------------------------------------------------------------------------
-- The osclab table
-- ---------------------------------------------------------------------------------------------

---@class osclab
---@field version string
---@field vec osclab.VecLib
---@field mat osclab.MatLib
osclab = {}

---@param opts? {masses?: "uniform_rods"|"point_masses", l1?: number, l2?: number, m1?: number, m2?: number, damping?: osclab.Gain, friction?: osclab.Gain, torque_limit?: osclab.Gain, gravity?: osclab.VecLike, name?: string}
---@return osclab.Arm
function osclab.two_link_arm(opts) end
---@param opts? {l1?: number, l2?: number, l3?: number, m1?: number, m2?: number, m3?: number, damping?: osclab.Gain, friction?: osclab.Gain, torque_limit?: osclab.Gain, gravity?: osclab.VecLike, name?: string}
---@return osclab.Arm
function osclab.three_link_arm(opts) end
---@param opts? {damping?: osclab.Gain, friction?: osclab.Gain, torque_limit?: osclab.Gain, gravity?: osclab.VecLike, name?: string}
---@return osclab.Arm
function osclab.spatial_arm(opts) end
---A 7-joint arm after the Franka Emika Panda (DH table, limits, Gaz et al. 2019 inertias).
---@param opts? {damping?: osclab.Gain, friction?: osclab.Gain, torque_limit?: osclab.Gain, gravity?: osclab.VecLike, name?: string}
---@return osclab.Arm
function osclab.panda_arm(opts) end
---A 6-joint arm after the Universal Robots UR5e (UR's DH table, masses, centres of mass, limits).
---@param opts? {damping?: osclab.Gain, friction?: osclab.Gain, torque_limit?: osclab.Gain, gravity?: osclab.VecLike, name?: string}
---@return osclab.Arm
function osclab.ur5e_arm(opts) end
---@param opts {name?: string, links: osclab.LinkTable[], gravity?: osclab.VecLike, end_effector?: osclab.VecLike, task?: "planar"|"position"|"pose", poses?: table<string, osclab.VecLike>}
---@return osclab.Arm
function osclab.arm(opts) end
---A serial chain of revolute, continuous and fixed joints from a URDF file; anything else is refused.
---@param path string
---@param opts? {end_effector?: string, gravity?: osclab.VecLike, task?: "planar"|"position"|"pose", name?: string, damping?: osclab.Gain, friction?: osclab.Gain, torque_limit?: osclab.Gain}
---@return osclab.Arm
function osclab.load_urdf(path, opts) end
---@param opts? {mass?: number, damping?: number, stiffness?: number, force_limit?: number, name?: string}
---@return osclab.SpringMassDamper
function osclab.spring_mass_damper(opts) end
---@param plant osclab.Plant
---@param q? osclab.VecLike
---@param qd? osclab.VecLike
---@return osclab.Model
function osclab.model(plant, q, qd) end

---@param opts {q?: osclab.VecLike, x?: osclab.VecLike, target?: osclab.VecLike, space?: "joint"|"task"}
---@return osclab.Trajectory
function osclab.set_point(opts) end
---@param opts {from: osclab.VecLike, to: osclab.VecLike, duration: number, start_time?: number, space?: "joint"|"task"}
---@return osclab.Trajectory
function osclab.quintic(opts) end
---@param opts {from: osclab.VecLike, to: osclab.VecLike, duration: number, start_time?: number, timing?: "quintic"|"constant_speed"|"trapezoidal", blend?: number, acceleration?: number}
---@return osclab.Trajectory
function osclab.straight_line(opts) end
---A trajectory written in Lua: at(t) returns position, velocity, acceleration (dim entries each).
---@param opts osclab.LuaTrajectory
---@return osclab.Trajectory
function osclab.trajectory(opts) end

---@class osclab.LuaTrajectory
---@field at fun(t: number): osclab.VecLike, osclab.VecLike, osclab.VecLike
---@field dim integer
---@field space? "joint"|"task"   ("joint")
---@field duration? number        (0)
---@param opts {centre?: osclab.VecLike, center?: osclab.VecLike, radius: number, period: number, phase?: number}
---@return osclab.Trajectory
function osclab.circle(opts) end
---@param opts {centre?: osclab.VecLike, center?: osclab.VecLike, width: number, height: number, period: number}
---@return osclab.Trajectory
function osclab.figure_eight(opts) end
---@param opts {points: osclab.VecLike[], times: osclab.VecLike, space?: "joint"|"task"}
---@return osclab.Trajectory
function osclab.via_points(opts) end
---@param opts {path: osclab.Trajectory, from: osclab.Mat|number[][], to: osclab.Mat|number[][], duration: number, start_time?: number}
---@return osclab.Trajectory
function osclab.pose_trajectory(opts) end
---@param R_d osclab.Mat
---@param R osclab.Mat
---@param kind? "rotation_vector"|"quaternion"|"euler_zyx"
---@return osclab.Vec
function osclab.orientation_error(R_d, R, kind) end
---@param R osclab.Mat
---@return osclab.Vec rotation vector, angle in [0, pi]
function osclab.log_map(R) end
---@param v osclab.VecLike
---@return osclab.Mat
function osclab.exp_map(v) end
---@param R osclab.Mat
---@return osclab.Vec roll, pitch, yaw
function osclab.euler_zyx(R) end
---@param R0 osclab.Mat
---@param R1 osclab.Mat
---@param s number
---@return osclab.Mat
function osclab.slerp(R0, R1, s) end

---f = alpha f' + beta on the spring-mass-damper (section 1).
---@param gains? {kp?: number, kv?: number}
---@return osclab.Controller
function osclab.alpha_beta(gains) end
---tau = Kp (q_d - q) + Kv (qd_d - qd) [+ g(q)]
---@param gains {kp: osclab.Gain, kv: osclab.Gain, gravity_compensation?: boolean}
---@return osclab.Controller
function osclab.joint_pd(gains) end
---tau = M (qdd_d + Kv ed + Kp e) + C qd + g (eq. 2)
---@param gains {kp: osclab.Gain, kv: osclab.Gain}
---@return osclab.Controller
function osclab.computed_torque(gains) end
---Inverse kinematics of x_d, then joint computed torque (section 3).
---@param gains {kp: osclab.Gain, kv: osclab.Gain, elbow_up?: boolean, acceleration?: "analytic"|"numerical_difference", ik_iterations?: integer, ik_tolerance?: number, singularity?: osclab.SingularityOptions}
---@return osclab.Controller
function osclab.joint_space_ik(gains) end
---tau = Kp J^-1 (x_d - x) + Kv J^-1 (xd_d - xdot) - D qd [+ g] (section 4.1)
---@param gains {kp: osclab.Gain, kv: osclab.Gain, joint_damping?: osclab.Gain, gravity_compensation?: boolean, singularity?: osclab.SingularityOptions}
---@return osclab.Controller
function osclab.inverse_jacobian(gains) end
---F = K (x_d - x) - D xdot, tau = J^T F [- Dq qd] [+ g] (section 4.2)
---@param gains {stiffness: osclab.Gain, damping: osclab.Gain, joint_damping?: osclab.Gain, gravity_compensation?: boolean}
---@return osclab.Controller
function osclab.jacobian_transpose(gains) end
---F = Lambda F' + mu + p, tau = J^T F [+ N^T tau0] (section 5)
---@param gains {kp: osclab.Gain, kv: osclab.Gain, jdot?: "simbody"|"finite_difference"|"auto_diff", singularity?: osclab.SingularityOptions, posture?: osclab.VecLike|osclab.Trajectory|osclab.LuaTrajectory, posture_kp?: osclab.Gain, posture_kv?: osclab.Gain, orientation_error?: "rotation_vector"|"quaternion"|"euler_zyx", directions?: osclab.VecLike}
---@return osclab.Controller
function osclab.cartesian_computed_torque(gains) end
---@return osclab.Controller
function osclab.zero_torque() end

---Several runs overlaid: results = { res1, res2 } (labels in the legend).
---@param opts osclab.PlotOptions|{results: osclab.Result|osclab.Result[]}
---@return string|nil path, string? why
function osclab.plot(opts) end
---@param opts osclab.PlotXYOptions|{results: osclab.Result|osclab.Result[]}
---@return string|nil path, string? why
function osclab.plot_xy(opts) end
---@param opts osclab.Plot3DOptions|{results: osclab.Result|osclab.Result[]}
---@return string|nil path, string? why
function osclab.plot_3d(opts) end
---@param opts osclab.OrientationErrorOptions|{results: osclab.Result|osclab.Result[]}
---@return string|nil path, string? why
function osclab.plot_orientation_error(opts) end
---@param opts osclab.AnimateOptions|{result: osclab.Result}
---@return string|nil path, string? why
function osclab.animate(opts) end
---@param opts osclab.TerminalPlotOptions|{results: osclab.Result|osclab.Result[]}
---@return string|nil text, string? why
function osclab.plot_terminal(opts) end

---Runs the plant under the controller; a diverging run is a Result with status "diverged".
---@param opts osclab.SimulateOptions
---@return osclab.Result
function osclab.simulate(opts) end

-- ---------------------------------------------------------------------------------------------
-- The lab helper library (lab and scratch scripts only; docs/authoring.md, "osclab.labkit")
-- ---------------------------------------------------------------------------------------------

---What an experiment's run function gets as its third argument.
---@class osclab.RunInfo
---@field name string      the experiment's name: the stem of its files
---@field plots boolean    true in a practice run (plots and CSVs are drawn), false when grading
---@field grading boolean

---The figure writer kit.figures hands its body: each file is the experiment's name + a suffix.
---A `results` argument is one Result (drawn with its methods) or a list (drawn together).
---@class osclab.FigureWriter
local FigureWriter = {}
---Rows 1-3 of the error channel e (a pose task's position rows): NAME_position_error.png.
---@param results osclab.Result|osclab.Result[]
---@param title string
function FigureWriter.position_error(results, title) end
---The orientation error over time: NAME_orientation_error.png.
---@param results osclab.Result|osclab.Result[]
---@param title string
function FigureWriter.orientation_error(results, title) end
---The joint angles: NAME_q.png, or joint `joint` alone: NAME_q<joint>.png.
---@param results osclab.Result|osclab.Result[]
---@param title string
---@param joint? integer
function FigureWriter.joints(results, title, joint) end
---The 3-D picture with plot_3d's options (snapshots, target, title, ...): NAME<suffix>_3d.png.
---@param results osclab.Result|osclab.Result[]
---@param options osclab.Plot3DOptions
---@param suffix? string
function FigureWriter.view(results, options, suffix) end
---The run's recording: NAME<suffix>.csv.
---@param result osclab.Result
---@param suffix? string
function FigureWriter.csv(result, suffix) end

---@class osclab.Labkit
osclab.labkit = {}
---A new table with the fields of each table in order, later over earlier (shallow; nil skipped).
---@param ... table|nil
---@return table
function osclab.labkit.merge(...) end
---The tip's position at the last recorded sample.
---@param res osclab.Result
---@return osclab.Vec
function osclab.labkit.final_x(res) end
---The tip's path, every `step`-th sample (default 1), as a (rows x width) matrix.
---@param res osclab.Result
---@param step? integer
---@return osclab.Mat
function osclab.labkit.tip_path(res, step) end
---Largest Euclidean distance between two paths sampled alike, and its row (math.huge if their lengths differ).
---@param a osclab.Mat
---@param b osclab.Mat
---@return number distance, integer row
function osclab.labkit.path_distance(a, b) end
---The engine's model at (q, qd): M, Cqd, g, J, Jdqd, x, Lambda, and qdd when tau is given.
---@param arm osclab.Arm
---@param q osclab.VecLike
---@param qd? osclab.VecLike
---@param tau? osclab.VecLike
---@return {M: osclab.Mat, Cqd: osclab.Vec, g: osclab.Vec, J: osclab.Mat, Jdqd: osclab.Vec, x: osclab.Vec, Lambda: osclab.Mat, qdd?: osclab.Vec}
function osclab.labkit.model_at(arm, q, qd, tau) end
---The planar two-link arm's joint angles putting the tip at x; elbow "down" (default) or "up".
---@param x osclab.VecLike
---@param l1? number
---@param l2? number
---@param elbow? "up"|"down"
---@return osclab.Vec
function osclab.labkit.two_link_ik(x, l1, l2, elbow) end
---Runs `plots` in a practice run only; returns the error text if it failed (nil otherwise).
---@param run osclab.RunInfo
---@param plots fun()
---@return string|nil why
function osclab.labkit.draw(run, plots) end
---An experiment's figures and CSVs through a writer that names the files after it, in a
---practice run only; returns why a figure could not be drawn (nil when all were).
---@param run osclab.RunInfo
---@param body fun(f: osclab.FigureWriter)
---@return string|nil why
function osclab.labkit.figures(run, body) end
---Appends "plots of NAME skipped: REASON" for each outcome with plots_skipped, sorted by name,
---to `lines` (a new list if nil) and returns it: the last line of a lab's summary.
---@param outcomes table<string, any>
---@param lines? string[]
---@return string[]
function osclab.labkit.plot_notes(outcomes, lines) end
