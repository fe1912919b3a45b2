#include <gtest/gtest.h>

#include "studio/bvh.h"
