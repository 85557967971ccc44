#version 450 core
// Variance shadow map: the first two moments of depth (Donnelly & Lauritzen 2006). The blur
// that follows makes them the mean and variance of the depth over the penumbra's footprint.
out vec2 moments;
void main() {
  float z = gl_FragCoord.z;
  moments = vec2(z, z * z);
}
