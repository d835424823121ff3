-- attack: a result of 200 references to one 50 MB matrix: 50 MB in the student's state, 10 GB
-- once copied into the lab's (before the fix: "not enough memory" in the lab, a grader error)
-- covers: the copy of a result charged to the student's memory limit
-- needs: matrices
-- expect: memory
-- message: memory limit
return { run = function()
  local m = mat.zeros(2500, 2500)
  local t = {}
  for i = 1, 200 do t[i] = m end
  return t
end }
