# Service return code (industrial_msgs, vendored).
int8 val
int8 SUCCESS=1
int8 FAILURE=-1
