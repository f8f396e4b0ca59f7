#include "rcx_sense.h"

qu8 rcx_light_pct(qu16 raw10)
{
    qu16 v;
    if (raw10 > 1023)
        raw10 = 1023;
    v = (qu16)(raw10 / 7u);
    if (v >= 147)
        return 0;
    v = (qu16)(147u - v);
    return (qu8)(v > 100 ? 100 : v);
}

qu8 rcx_touch_closed(qu16 raw10)
{
    return (qu8)(raw10 < RCX_TOUCH_BELOW);
}
