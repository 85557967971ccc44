// Hair fibres lit by the face's three lights: Kajiya-Kay (the tangent is the strand's
// direction) with Marschner's two shifted highlights, the white R and the hair-coloured TRT.
// Shared by the shell hair (hair.vert, per vertex) and an imported avatar's hair cards
// (face.frag, VAGUS_MATERIAL, per pixel): the renderer inserts this file after the #version
// line and the defines of both, so it reads no uniforms of its own.

float pow8(float x) {
  x *= x;
  x *= x;
  return x * x;
}

// tangent: the strand's direction; n: the surface normal; v: toward the viewer; hue: the
// hair's colour at unit sum (the TRT highlight's); visibility: the key light's.
void hair_light(vec3 tangent, vec3 n, vec3 v, vec3 hue, float visibility, vec3 dirs[3],
                vec3 cols[3], out vec3 diffuse, out vec3 specular) {
  vec3 t1 = normalize(tangent + 0.12 * n), t2 = normalize(tangent - 0.12 * n);
  diffuse = vec3(0.0);
  specular = vec3(0.0);
  for (int i = 0; i < 3; ++i) {
    vec3 l = dirs[i];
    vec3 hv = normalize(l + v);
    float tl = dot(tangent, l), th1 = dot(t1, hv), th2 = dot(t2, hv);
    vec3 light = cols[i] * (i == 0 ? visibility : 1.0);
    diffuse += light * sqrt(max(1.0 - tl * tl, 0.0)) * clamp(dot(n, l) * 0.5 + 0.5, 0.0, 1.0);
    // The highlights fade over the terminator: cut there (a step), a light's edge drew a
    // dark, sharp-edged patch on the hair where it turned away (above the ear in three-quarter
    // view). The key is a soft light, and the lobes wrap around each fibre.
    float facing = smoothstep(-0.1, 0.4, dot(n, l));
    float r = 0.05 * pow8(pow8(max(1.0 - th1 * th1, 0.0)));  // (sin)^128: narrow, white
    specular += light * facing * (vec3(r) + 0.18 * hue * pow8(max(1.0 - th2 * th2, 0.0)));
  }
}
