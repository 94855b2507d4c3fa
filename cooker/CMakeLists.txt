# cooker: program and library land with its issue
