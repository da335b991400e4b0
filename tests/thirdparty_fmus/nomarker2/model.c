/* nomarker2: jacobian2 (the same model and derivative) whose modelDescription declares
 * providesDirectionalDerivative but not the org.pcosim step-Jacobian marker: a master must not
 * take its derivatives for step Jacobians. */
#include "../jacobian2/model.c"
