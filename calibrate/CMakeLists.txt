# calibrate: program and library land with its issue
