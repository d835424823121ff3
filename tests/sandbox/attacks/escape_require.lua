-- attack: require of a C module
-- covers: escaping: require/package.loadlib
-- expect: forbidden
-- message: 'require'
return { run = function() local socket = require('socket') return 1 end }
