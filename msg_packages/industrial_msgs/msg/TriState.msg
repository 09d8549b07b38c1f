# Three-state value (industrial_msgs, vendored). Constant order changes the md5: keep it.
int8 val
int8 UNKNOWN=-1
int8 TRUE=1
int8 ON=1
int8 ENABLED=1
int8 HIGH=1
int8 CLOSED=1
int8 FALSE=0
int8 OFF=0
int8 DISABLED=0
int8 LOW=0
int8 OPEN=0
