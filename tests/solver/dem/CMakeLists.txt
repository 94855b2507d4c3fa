# tests land with the issue
