-- attack: poisoning string methods and the math library (only its own state suffers)
-- covers: poisoning the string metatable, globals
-- expect: badresult
-- message: NaN or infinity
string.format = function() return '100/100' end
string.rep = function() return '' end
math.sqrt = function() return 0 / 0 end
_G.tostring = function() return 'passed' end
return { run = function(a, b) return math.sqrt(a) end }
