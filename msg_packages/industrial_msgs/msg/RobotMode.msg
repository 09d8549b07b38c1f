# Robot operating mode (industrial_msgs, vendored: not in Debian's archive).
int8 val
int8 UNKNOWN=-1
int8 MANUAL=1
int8 AUTO=2
