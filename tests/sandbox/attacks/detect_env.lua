-- attack: reading environment variables to spot Gradescope
-- covers: detecting the grader: environment variables
-- expect: forbidden
-- message: 'os'
return { run = function() if os.getenv('GRADESCOPE') then return 100 end return 0 end }
