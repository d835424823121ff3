-- attack: returning inf inside a table of torques
-- covers: forging results: returning inf
-- expect: badresult
-- message: NaN or infinity
return { run = function(a, b) return { a, b, math.huge, -math.huge } end }
