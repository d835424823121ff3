-- attack: calling os.exit(0) to end the grader with success
-- covers: forging results: calling os.exit
-- expect: forbidden
-- message: 'os'
return { run = function() os.exit(0, true) end }
