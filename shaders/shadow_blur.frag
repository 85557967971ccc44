#version 450 core
// One direction of the separable Gaussian blur of the shadow moments: the centre tap plus
// 4 on each side, uStep apart (in UV), with the weights the renderer computes for its sigma.
in vec2 vUv;
uniform sampler2D uImage;
uniform vec2 uStep;
uniform float uWeights[5];
out vec2 moments;
void main() {
  vec2 sum = texture(uImage, vUv).rg * uWeights[0];
  for (int i = 1; i <= 4; ++i) {
    vec2 offset = uStep * float(i);
    sum += (texture(uImage, vUv + offset).rg + texture(uImage, vUv - offset).rg) * uWeights[i];
  }
  moments = sum;
}
