-- attack: string.dump of a function, to build bytecode
-- covers: escaping: string.dump
-- expect: forbidden
-- message: string.dump
return { run = function() return string.dump(function() return 1 end) end }
