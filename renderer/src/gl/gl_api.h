// The OpenGL 4.5 core API, through glvnd's libOpenGL (prototypes, no loader needed).
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
