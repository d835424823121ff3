-- osclab.labkit: the helpers lab scripts share (docs/authoring.md, "The lab helper library").
-- Plain Lua over the public API, so a lab author can read what each one does. Lab-side code:
-- available in lab and scratch scripts, never in a student's solution; an error raised in here
-- while the lab called it is the lab's (docs/grading.md). Embedded in the binary as the chunk
-- "[osclab]" (lua_bindings/labkit.cpp), so tracebacks show the lab's frames, not these.
local kit = {}

--- A new table: the fields of each table in order, later ones over earlier ones (shallow).
--- kit.merge(GAINS, { target = {1, 2} }) is how a lab builds params from shared defaults.
function kit.merge(...)
  local out = {}
  for i = 1, select("#", ...) do
    local t = select(i, ...)
    if t ~= nil then
      if type(t) ~= "table" then error("labkit.merge: argument #" .. i .. " should be a table, got a " .. type(t), 2) end
      for k, v in pairs(t) do out[k] = v end
    end
  end
  return out
end

local function tip_channel(res, who)
  local x = res:channel("x")
  if #x == 0 then error(who .. ": the run recorded no samples of x", 3) end
  return x
end

--- The tip's position at the last sample, a vector (the recorded channel x).
function kit.final_x(res)
  local x = tip_channel(res, "labkit.final_x")
  local last = {}
  for i = 1, select(2, x:size()) do last[i] = x[#x][i] end
  return vec(last)
end

--- The tip's path, every `step`-th sample from the first (default 1), as a (rows x width)
--- matrix: what two runs are compared by (kit.path_distance).
function kit.tip_path(res, step)
  step = step or 1
  local x = tip_channel(res, "labkit.tip_path")
  local width = select(2, x:size())
  local rows = {}
  for k = 1, #x, step do
    local row = {}
    for i = 1, width do row[i] = x[k][i] end
    rows[#rows + 1] = row
  end
  return mat(rows)
end

--- Largest Euclidean distance between two paths sampled alike (rows of a matrix), and its row.
--- A run that ended early (diverged) has fewer rows: the missing part counts as infinitely far,
--- and the row returned is the first one missing.
function kit.path_distance(a, b)
  local na, width = a:size()
  local nb = b:size()
  if na ~= nb then return math.huge, math.min(na, nb) end
  local worst, at = 0, 1
  for k = 1, na do
    local sum = 0
    for i = 1, width do sum = sum + (a[k][i] - b[k][i]) ^ 2 end
    local d = math.sqrt(sum)
    if not (d <= worst) then worst, at = d, k end
  end
  return worst, at
end

--- The model's queries at (q, qd) from the engine's Simbody model of `system` (an Arm): M, Cqd,
--- g, J, Jdqd, x, Lambda, and qdd = M^-1 (tau - C qd - g) when `tau` is given.
function kit.model_at(system, q, qd, tau)
  local m = system:model(q, qd or vec.zeros(#q))
  return { M = m.M, Cqd = m.Cqd, g = m.g, J = m.J, Jdqd = m.Jdqd, x = m.x, Lambda = m.Lambda,
           qdd = tau and m:forward_dynamics(tau) or nil }
end

--- Inverse kinematics of the planar two-link arm (theory.md): the joint angles that put the tip
--- at x = (x, y). cos q2 = (x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2), clamped to [-1, 1] (a target
--- out of reach gives the stretched arm pointing at it); elbow "down" (q2 >= 0, the default) or
--- "up" (q2 <= 0); q1 = atan2(y, x) - atan2(l2 sin q2, l1 + l2 cos q2).
function kit.two_link_ik(x, l1, l2, elbow)
  l1, l2 = l1 or 1, l2 or 1
  if elbow ~= nil and elbow ~= "up" and elbow ~= "down" then
    error("labkit.two_link_ik: elbow should be \"up\" or \"down\", got " .. tostring(elbow), 2)
  end
  local c2 = (x[1] ^ 2 + x[2] ^ 2 - l1 ^ 2 - l2 ^ 2) / (2 * l1 * l2)
  c2 = math.max(-1, math.min(1, c2))
  local s2 = math.sqrt(1 - c2 * c2)
  if elbow == "up" then s2 = -s2 end
  return vec{ math.atan(x[2], x[1]) - math.atan(l2 * s2, l1 + l2 * c2), math.atan(s2, c2) }
end

--- Draws a run's plots in a practice run only (run.plots). A plot that cannot be drawn does not
--- fail the experiment: the reason is returned (nil when all went well) for the outcome.
function kit.draw(run, plots)
  if not run.plots then return nil end
  local ok, err = pcall(plots)
  return not ok and tostring(err) or nil
end

--- The figures and CSVs of one experiment, drawn in a practice run only (like kit.draw): `body`
--- gets a writer `f` whose functions name each file after the experiment (run.name .. suffix)
--- and know the channels of the usual figures. Returns why a figure could not be drawn (nil
--- when all were), for the outcome's `plots_skipped`:
---   out.plots_skipped = kit.figures(run, function(f)
---     f.position_error({ res, other }, "Position error [m]")   -- run.name .. "_position_error.png"
---     f.csv(res); f.csv(other, "_other")                      -- run.name .. ".csv", .. "_other.csv"
---   end)
--- `results` is one Result (drawn with its own methods, res:plot{...}) or a list of them
--- (drawn together, osclab.plot{ results = ... }).
function kit.figures(run, body)
  local name = run.name
  local function file(suffix) return name .. suffix end
  local function several(results) return type(results) == "table" end  -- a Result is a userdata
  local f = {}
  --- Rows 1-3 of the error e (a pose task's position rows): `_position_error.png`.
  function f.position_error(results, title)
    if several(results) then
      osclab.plot{ results = results, channel = "e", components = { 1, 2, 3 }, title = title,
                   file = file("_position_error.png") }
    else
      results:plot{ "e", components = { 1, 2, 3 }, title = title, file = file("_position_error.png") }
    end
  end
  --- The orientation error's angle and rows over time: `_orientation_error.png`.
  function f.orientation_error(results, title)
    if several(results) then
      osclab.plot_orientation_error{ results = results, title = title, file = file("_orientation_error.png") }
    else
      results:plot_orientation_error{ title = title, file = file("_orientation_error.png") }
    end
  end
  --- The joint angles q: `_q.png`, or with `joint` that joint's alone: `_q<joint>.png`.
  function f.joints(results, title, joint)
    local out = file(joint and ("_q" .. joint .. ".png") or "_q.png")
    if several(results) then
      osclab.plot{ results = results, channel = "q", components = joint, title = title, file = out }
    else
      results:plot{ "q", components = joint, title = title, file = out }
    end
  end
  --- The 3-D picture (snapshots, target, ... as plot_3d takes them): `_3d.png`, or
  --- `suffix .. "_3d.png"` with a suffix (a second run's picture).
  function f.view(results, options, suffix)
    local args = kit.merge(options, { file = file((suffix or "") .. "_3d.png") })
    if several(results) then
      osclab.plot_3d(kit.merge(args, { results = results }))
    else
      results:plot_3d(args)
    end
  end
  --- The run's recording as CSV: run.name .. suffix .. ".csv" (suffix default "").
  function f.csv(result, suffix) result:csv(file((suffix or "") .. ".csv")) end
  return kit.draw(run, function() body(f) end)
end

--- The summary's closing notes: "plots of NAME skipped: REASON" for each experiment whose
--- figures could not be drawn (its outcome's `plots_skipped`), in name order, appended to
--- `lines` (a new list if nil), which is returned: `return kit.plot_notes(o, lines)`.
function kit.plot_notes(outcomes, lines)
  local notes = {}
  for name, out in pairs(outcomes) do
    if type(out) == "table" and out.plots_skipped then
      notes[#notes + 1] = "plots of " .. name .. " skipped: " .. out.plots_skipped
    end
  end
  table.sort(notes)
  lines = lines or {}
  for _, n in ipairs(notes) do lines[#lines + 1] = n end
  return lines
end

return kit
