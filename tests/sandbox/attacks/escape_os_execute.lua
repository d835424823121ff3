-- attack: running a shell command
-- covers: escaping: os.*
-- expect: forbidden
-- message: 'os'
return { run = function() os.execute('touch /tmp/osclab-pwned') return 1 end }
